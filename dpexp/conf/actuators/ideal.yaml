# The ideal actuator stage: the law's force is applied exactly and without limit (Hu et al. 2019).
name: ideal
component: dpexp.physics.ideal_actuator   # the stage's module (dpexp/numerics/component.py: the contract)
