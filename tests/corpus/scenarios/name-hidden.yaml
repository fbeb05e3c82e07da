# a hidden-folder name
name: .cache
