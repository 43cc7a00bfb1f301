# The policy nodes (lgpf_policy policy_node / policy_container). Only policy nodes declare these
# names, so they are given to every node. World and swarm: config/swarm.yaml.
/**:
  ros__parameters:
    checkpoint: ''            # a shipped checkpoint name or a path to a .npz; '' = the shipped actor for `robots` and the world's observation (observation '': K = 1-6 imitation_assigned_small, 7-100 imitation_assigned, 101+ imitation_claims; paper: PIC trained nearest to `robots`)
    action: auto              # auto (as the checkpoint declares: MADDPG-trained sampled, imitation-started deterministic) | sampled (Gumbel-softmax) | deterministic (softmax)
    seed: -1                  # sampled: robot i draws from seed + i; -1 = fresh entropy
