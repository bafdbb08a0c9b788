"""What a session leaves on disk: the sessions folder (atomic, schema-versioned files), archives, Rerun
recordings.

Reached from :mod:`studio.session` only; imports nothing of the studio but its exceptions.
"""
