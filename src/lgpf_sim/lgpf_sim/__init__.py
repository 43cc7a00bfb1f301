"""World model shared by training and nodes: dynamics, observations, reward, metrics, vectorized environment, classical baselines, and the sim node."""
