dbc: ../dbc/missing.dbc
vehicle: {gear_ratios: [4.696, x, .inf], final_drive: -1}
channels:
  tis: {message: TCM_Shafts, signal: TransInputSpeed}
shuffle: {method: magic}
foo: 1
