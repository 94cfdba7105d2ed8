# Paper eq. 1: uniform scale of the reference about its centroid by
# max_i sqrt(var_query,i / var_reference,i) over the principal components.
_target_: assemblycomplete.inference.scaling.PCAScaler
enabled: true
eps: 1.0e-9
