name: seed-hardware-comedi
plant: {type: pam-rig}
controller: {type: eafsmc, drive: volts}
sensors: {pressure: false}
simulation: {duration: 0.05}
metrics: {from: 0}
hardware:
  comedi:
    device: /dev/comedi0
    ao_subdevice: -1
    ao_channels: [0, 1]
    ao_range: -1
    volt_limits: [0, 10]
    safe_volts: 5
    encoder_device: /dev/comedi1
    counter_subdevice: -1
    counter_channels: [0, 1]
    counts_per_rev: 14400
    sign: [1, -1]
    zero_offset: [0, 0.5]
    counter_bits: 32
    vent_channels: [0, 1]
    equalise_channels: [2, 3]
    dio_device: /dev/comedi2
    dio_subdevice: -1
    dio_active_low: false
