"""Drivetrain co-simulation: the gear FMU between a motor, two shafts and a load (docs/drivetrain.md).

``system`` describes the drivetrain (components, parameters, connections),
``ssp`` writes and reads the SSP package, ``osp`` the OSP configuration,
``master`` is the fmpy-based master (Jacobi or Gauss-Seidel), ``engines`` runs
ecospy and libcosimpy, ``stability`` analyses the coupling step, ``checks`` the
physics, ``plots`` draws, ``cli`` is ``sbg cosim``.
"""
