# The library with its incomplete variants (the queries of the matching-accuracy experiment).
_target_: assemblycomplete.inference.library.load_library
include_incomplete: true
