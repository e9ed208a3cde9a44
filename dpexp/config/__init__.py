"""Configs: the dataclass schemas with the documented range of every number (``schema``), validation
(``validation``, ``checks``) and the resource budget of a job (``budget``).

May import dpexp.numerics, dpexp.physics and dpexp.control.
"""
