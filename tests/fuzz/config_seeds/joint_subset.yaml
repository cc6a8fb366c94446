name: upper
joints:
  - Spine
  - Spine1
  - Neck
  - Head
  - "RightArm"
  - 'LeftArm'
