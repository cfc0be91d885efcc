"""Scenario files shipped with jaxga, readable after any install (``jaxga.scenarios``)."""
