"""Trial-and-error relearning: eNAC, the extended Taguchi method and CMA-ES behind one interface."""
