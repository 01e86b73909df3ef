"""Many runs and what they show: sweeps and ROA maps on Dask (``sweeps``), the reproduction report (``report``), the
regression references (``references``), the sensors study, the optimal swing-up study and its check
(``optimal_study``, ``optimal_check``, ``optimize``), the robustness benchmark (``benchmark``) and the speed
benchmarks (``bench``, ``bench_sweep``, ``bench_optimize``)."""
