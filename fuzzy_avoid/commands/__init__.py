"""Subcommands of `fuzzy-avoid`: each module here defines ``register(subparsers)``.

Keep module-level imports light (argparse, pathlib): heavy imports go inside the command
functions, so that `fuzzy-avoid --help` does not pay for numpy, matplotlib or rclpy.
"""
