"""Keyboard teleoperation, MCAP demonstration recording and the scripted demonstrator."""
