# Small synthetic MPEM calibration for tests (written for emns; not a real system).
System_Name: Test_Two_Coil
Workspace_Dimensions:
  - [-0.02, 0.02]
  - [-0.02, 0.02]
  - [-0.02, 0.02]
Coil_List:
  - Coil_0
  - Coil_1
Coil_0:
  Source_List:
    - Src_0
  Src_0:
    A_Coeff: ~
    B_Coeff:
      - 1.0e-06
    Source_Direction: [0.0, 0.0, -1.0]
    Source_Position: [0.0, 0.0, 0.1]
Coil_1:
  Source_List:
    - Src_0
  Src_0:
    A_Coeff: ~
    B_Coeff:
      - 1.0e-06
    Source_Direction: [-1.0, 0.0, 0.0]
    Source_Position: [.inf, 0.0, 0.0]
