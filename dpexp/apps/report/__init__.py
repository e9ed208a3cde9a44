"""The paper's Table 1 and Figs. 1-2, and metric-against-gain plots of a sweep (``dpexp report``).

Part of dpexp.apps: reads and writes run files and sweep tables through dpexp.io.
"""
