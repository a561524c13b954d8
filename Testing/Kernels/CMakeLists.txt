# Kernels tests
