# vio_core: the estimator and its math. Depends on rt, Eigen and OpenCV only; never includes a Linux header.
