"""What a run is made of: the scenario files (``scenario``, its key reference ``scenario_reference``), the blocks'
parameters as FMU variables (``parameters``), the SSP system files (``ssp``), the LQR designs of a scenario
(``design``) and ``acrobike show`` (``show``)."""
