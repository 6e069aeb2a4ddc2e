"""Benchmarks that run the engine and print figures (never pass/fail): the DEM kernel
(:mod:`rig.bench.dem`, beside LAMMPS), speed against error of the fidelity settings
(:mod:`rig.bench.accuracy`), the steady-state rules against long records (:mod:`rig.bench.steady`)."""
