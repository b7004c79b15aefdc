"""The running loop: a session, its compiled closed-loop kernel, batches and recording."""
