"""Measuring a run: the thesis's numbers of a trace (``numbers``), the balance criterion (``criterion``) and a run
held against its scenario's expected outcome (``compare``)."""
