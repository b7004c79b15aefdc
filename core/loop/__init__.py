"""The running loop: a session, its closed loop in C, batches on MuJoCo's batch, recording."""
