name: seed-robust-adaptation
plant: {type: pam-rig}
reference: {type: sinusoid, amplitude: [0.6, 0.6], frequency: [0.1, 0.13]}
sensors: {noise_std: 5.0e-4, velocity: kalman}
controller:
  type: eafsmc
  premise_gain: [0.25, 0.5]
  adaptation: {dead_zone: noise, dead_zone_sigmas: 1.5, leakage: e, leakage_rate: 2}
controllers:
  sofsmc: {adaptation: {dead_zone: width, dead_zone_width: [0.01, 0.02], leakage: sigma, leakage_rate: 0.1}}
  fcmac-smc: {law: lyapunov, adaptation: {dead_zone: noise, leakage: sigma, leakage_rate: 0.05}}
simulation: {duration: 0.05}
metrics: {from: 0}
