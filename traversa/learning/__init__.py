"""Learning (Sec. IV): ReliefF's relevant features, the paper's training protocol (threshold
search, one linear SVM per action) and the saved models.

The names a user imports: :class:`ReliefF` (a scikit-learn feature selector),
:func:`load_models` and the :class:`ModelSet` it returns (``ModelSet.predict``: per action,
afforded or not, for a feature vector).
"""

from traversa.learning.models import ModelSet, load_models
from traversa.learning.relieff import ReliefF

__all__ = ["ModelSet", "ReliefF", "load_models"]
