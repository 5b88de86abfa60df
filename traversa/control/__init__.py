"""Control (Sec. V-B, Fig. 3): the affordance-based controller and the baselines it is
compared with."""
