"""Actor-learner plumbing: rollout workers, a versioned parameter store, serial and Ray runners."""
