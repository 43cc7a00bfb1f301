"""The ROS-free world model: world parameters, MPE and diff-drive dynamics, observation, reward, the
four metrics, sampling, the vectorized training env, episodes, and the controllers that act in it."""
