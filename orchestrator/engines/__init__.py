"""The engines that run a setup: in process (``direct``, the batch engine ``batch`` with its numba build ``jit``,
the blocks as objects ``blocks``) and through the FMUs (the co-simulation ``master``, watched in a child process by
``isolated``). Each takes an orchestrator.runtypes.Setup and returns RECORD_DTYPE rows."""
