"""Progress callbacks shared by the pure layers, the features and the CLI."""


def progress_part(progress, low, high):
    """A progress callback for the part [low, high] of a longer job, so the bar does not start
    again at 0 % with each stage: fraction in 0..1 mapped there, any further arguments (a
    message) passed on.  None stays None."""
    if progress is None:
        return None
    return lambda fraction, *rest: progress(float(low + (high - low) * fraction), *rest)
