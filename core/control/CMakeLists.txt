# coop_control: the paper's control law (Eigen only). Owned by issue 3.
