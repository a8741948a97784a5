# Light turbulence measured by an RTK-class navigation solution: the conditions' acceptance case.
base: ../paper_diamond.yaml
name: turbulence_light_rtk
description: paper_diamond in light turbulence with RTK-class sensors.
disturbances:
  wind:
    turbulence: {level: light}
  sensor_preset: rtk
