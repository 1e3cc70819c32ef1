"""Pure array kernels (visibility, bitsets, SOM step, 2-opt), shipped as gridplan.kernels."""
