# Ray cluster launcher file for two machines you can reach over SSH (Ray's "local" provider):
#   ray up configs/ray/two-machines.yaml      # installs safeland, starts Ray on both
#   ray attach configs/ray/two-machines.yaml  # a shell on the head machine, then:
#   safeland sweep configs/sweeps/rewards-by-seed.yaml --out /shared/runs/sweep --address auto
#   ray down configs/ray/two-machines.yaml
# A sweep's --out must be on a file system both machines mount at the same path (e.g. NFS):
# every trial writes its run directory there and Tune keeps its state there.
cluster_name: safeland

provider:
    type: local
    head_ip: HEAD_HOSTNAME
    worker_ips: [WORKER_HOSTNAME]

auth:
    ssh_user: YOUR_USERNAME
    ssh_private_key: ~/.ssh/id_rsa

# With the local provider every listed machine is started: one worker besides the head.
min_workers: 1
max_workers: 1

# The same safeland checkout on every machine (rsynced from here to the remote path).
file_mounts: {
    "~/safeland": "/path/to/your/safeland/checkout",
}

setup_commands:
    - python3 -m venv ~/safeland-venv
    # torch first: the CPU build (an unpinned torch pulls CUDA).
    - ~/safeland-venv/bin/pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu
    - ~/safeland-venv/bin/pip install -e '~/safeland[sb3,ray]'

head_start_ray_commands:
    - ~/safeland-venv/bin/ray stop
    - ulimit -c unlimited; ~/safeland-venv/bin/ray start --head --port=6379 --autoscaling-config=~/ray_bootstrap_config.yaml

worker_start_ray_commands:
    - ~/safeland-venv/bin/ray stop
    - ~/safeland-venv/bin/ray start --address=$RAY_HEAD_IP:6379
