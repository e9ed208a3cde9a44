"""Control laws, each a loop component (dpexp.numerics.component): the RBF-NN laws of Hu et al. (2019)
(``proposed_law``, ``baseline_law``; their compiled kernel ``nn``, its numpy twin ``proposed`` with
``rbf``) and the open loop (``open_loop``).

May import dpexp.numerics and dpexp.physics; never Hydra, OmegaConf, h5py or matplotlib.
"""
