# The "no scaling" ablation: the reference keeps its own size (factor 1).
_target_: assemblycomplete.inference.scaling.PCAScaler
enabled: false
eps: 1.0e-9
