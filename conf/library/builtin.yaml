# The procedural object library shipped with the inference package (complete objects only).
_target_: assemblycomplete.inference.library.load_library
include_incomplete: false
