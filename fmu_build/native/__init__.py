"""The native FMUs SBGMeshNative.fmu (FMI 2.0) and SBGMeshNative3.fmu (FMI 3.0): sbg_fmu's numba
kernels compiled to one object with no Python in it, behind a C layer that holds FMI plumbing only
(:mod:`fmu_build.native.build`)."""
