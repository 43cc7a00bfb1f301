"""Actor and critic networks, MADDPG + PIC training, checkpoints, evaluation, and the policy node."""
