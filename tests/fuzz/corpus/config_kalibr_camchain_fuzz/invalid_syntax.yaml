cam0:
  intrinsics: [300.0, 300.0
  resolution: {640, 480
  &a *a : [[[[
