# No registration: the (scaled) reference stays where it is.
defaults:
  - ours
  - _self_
config:
  method: none
