"""Style-adaptive Dynamic Movement Primitives (Zhao et al. 2014)."""
