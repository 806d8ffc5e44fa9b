"""The physics and numerics of the scheme, independent of any run: smoothing kernels, the paper's
equations as per-pair summands, density diffusion, the accuracy options, the von Neumann analysis,
and the exact solutions the runs are measured against."""
