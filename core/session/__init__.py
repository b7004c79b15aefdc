"""The session layer: ``Session`` (a run of the closed loop), ``SessionBatch``
(many on MuJoCo's batch), the copies viewers read and a session saved and made again.
It sits above core/loop (the compiled loop and its Python side), below the experiments,
the lab and the command line."""
