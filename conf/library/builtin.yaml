# The procedural object library shipped with the library package (complete objects only):
# load_library's defaults, stored by the code as option `load_library`.
defaults:
  - load_library
  - _self_
