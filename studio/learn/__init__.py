"""The thesis's learning algorithms on numpy arrays: no MuJoCo, no I/O, no threads."""
