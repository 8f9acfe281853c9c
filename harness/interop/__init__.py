"""The FMUs in other hosts: the interoperability matrix (:mod:`.matrix`: fmpy, ecospy, libcosimpy and a C
host, :file:`c_host/host.c`) and the environment a non-Python host needs (:mod:`.host_env`)."""
