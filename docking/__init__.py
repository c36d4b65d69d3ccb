"""Mode-based hybrid docking of surface vessels, built on :mod:`hybrid`."""
