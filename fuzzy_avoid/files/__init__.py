"""The project's file formats: rule-base JSON, fuzzylite FLL, learner checkpoints, atomic writes."""
