"""Zero-order Takagi-Sugeno ANFIS: parameters, forward pass, genfis1 init, hybrid training, planes."""

from dsgen.anfis.params import AnfisParams, rule_mf_indices

__all__ = ["AnfisParams", "rule_mf_indices"]
