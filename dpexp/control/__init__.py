"""Control laws: the RBF network (``rbf``), the proposed law (``proposed``), the baseline, the open loop,
and the compiled law and load kernels of the loop (``kernels``), each with its numpy twin.

May import dpexp.numerics and dpexp.physics; never Hydra, OmegaConf, h5py or matplotlib.
"""
