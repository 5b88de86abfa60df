"""The one kind of error a user sees: a problem with their input, said in one line.

Every module's own error (a bad params file, scene, dataset, point cloud or model file)
derives from :class:`TraversaError`, so the command line reports them all the same way,
with exit status 2, and never a traceback.
"""


class TraversaError(ValueError):
    """A problem with the given input, explained in one line that names it."""
