# The library with its incomplete variants (the queries of the matching-accuracy experiment).
defaults:
  - load_library
  - _self_

include_incomplete: true
