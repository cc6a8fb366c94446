inner: vqvae
inner_config: {vq: {codebook_size: 128}, network: {width: 64}}
preset: arms-torso
training: together
parts:
  - {name: torso, joints: [Spine, Spine1, Spine2, Spine3, Neck, Neck1, Head], root: true}
  - {name: left_arm, joints: [LeftShoulder, LeftArm, LeftForeArm, LeftHand]}
  - {name: right_arm, joints: [RightShoulder, RightArm, RightForeArm, RightHand]}
