"""Learning (Sec. IV): ReliefF's relevant features, the paper's training protocol (threshold
search, one linear SVM per action) and the saved models."""
