"""Scenario expectations: what a run must show, checked at its end (``expect:`` in a scenario).

catalogue: which metrics and series a scenario's runs produce (validation before the run);
series: the time series kept for the expectations; evaluate: the pure check of a finished run.
"""
