cam1: {camera_model: omni}
cam0: !!binary AAAA
