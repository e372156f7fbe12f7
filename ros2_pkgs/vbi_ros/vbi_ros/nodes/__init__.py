"""The nodes of the graph, one per module, each with its ``main()``."""

from vbi_ros.blas import single_threaded_blas_by_default

# Before any submodule imports numpy (see vbi_ros.blas).
single_threaded_blas_by_default()
