# an absolute name (the default output is results/<name>/)
name: /tmp/pamctl-victim
