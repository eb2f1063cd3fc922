"""The growth exponent every bench prints: the least-squares slope of log(cost) over log(size)."""
import math

import numpy as np


def exponent(sizes, costs):
    """Slope of log(costs) over log(sizes); nan for fewer than two points."""
    if len(sizes) < 2:
        return math.nan
    return float(np.polyfit(np.log(sizes), np.log(costs), 1)[0])
