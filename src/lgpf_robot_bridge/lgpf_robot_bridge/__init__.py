"""Velocity offset to position target with the 0.1 s halt, diff-drive following, observations from tracked poses, and the bridge node."""
