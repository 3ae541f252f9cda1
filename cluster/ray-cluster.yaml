# Ray cluster launcher config for physlearn on AWS (https://docs.ray.io/en/latest/cluster/vms/references/ray-cluster-configuration.html).
# Run from the repository root (file_mounts copies "." to every node):
#   ray up cluster/ray-cluster.yaml
#   ray dashboard cluster/ray-cluster.yaml &        # forwards the dashboard (port 8265) to localhost
#   ray job submit --address http://127.0.0.1:8265 --working-dir . \
#       --runtime-env-json '{"excludes": ["/.venv", "/runs", "/data", "/checkpoints", "/build", "/dist", ".git", "*.pt"],
#                            "env_vars": {"RAY_JOB_STOP_WAIT_TIME_S": "60"}}' \
#       -- python -m physlearn agent pretrain-catch --config catch --set rollout.workers=16 \
#          --set run_dir=/home/ubuntu/physlearn-runs/catch
#   ray rsync-down cluster/ray-cluster.yaml /home/ubuntu/physlearn-runs/ runs/cluster/   # fetch the outputs
#   ray down cluster/ray-cluster.yaml
# The head runs the job's driver, which is the learner, and offers no CPUs to tasks (num-cpus 0), so rollout actors
# (1 CPU each) land on the workers, never beside the learner. Outputs go to STORAGE on the head (below); `ray down`
# deletes the head's disk, so rsync them down first (or mount EFS at that path).
cluster_name: physlearn
max_workers: 4
upscaling_speed: 1.0
idle_timeout_minutes: 10

provider:
  type: aws
  region: eu-west-1
  availability_zone: eu-west-1a
  cache_stopped_nodes: false

auth:
  ssh_user: ubuntu

available_node_types:
  head:
    resources: {"CPU": 0}          # the learner's node: no rollout actors, no data-generation tasks
    node_config:
      InstanceType: c6i.xlarge
      ImageId: ami-0905a3c97561e0b69   # Ubuntu 22.04 LTS (Python 3.10), eu-west-1; replace for your region
  cpu_worker:
    min_workers: 1
    max_workers: 4
    resources: {"CPU": 16}
    node_config:
      InstanceType: c6i.4xlarge
      ImageId: ami-0905a3c97561e0b69

head_node_type: head

# The checkout, on every node; .gitignore's rules keep .venv, runs/, data/ and checkpoints out of the copy.
file_mounts:
  /home/ubuntu/physlearn: .
rsync_filter:
  - .gitignore

# Every node: a venv with torch's CPU build, the submitting machine's Ray, then physlearn itself, which brings every
# other dependency with pyproject.toml's bounds (nothing listed twice here). Keep the Ray pin equal to the Ray you
# run `ray up` and `ray job submit` with.
setup_commands:
  - sudo apt-get update -y && sudo apt-get install -y python3-pip python3-venv
  - test -d ~/venv || python3 -m venv ~/venv
  - grep -q 'venv/bin' ~/.bashrc || sed -i '1i export PATH=$HOME/venv/bin:$PATH' ~/.bashrc
  - ~/venv/bin/pip install --upgrade pip
  - ~/venv/bin/pip install "torch>=2.4,<2.14" --index-url https://download.pytorch.org/whl/cpu
  - ~/venv/bin/pip install "ray[default]==2.61.0"
  - ~/venv/bin/pip install ~/physlearn
  - mkdir -p /home/ubuntu/physlearn-runs   # STORAGE: the run directories the job commands name

# `ray stop` is right here: each node is a machine of this cluster alone (never run it on a shared machine).
head_start_ray_commands:
  - ray stop
  - ray start --head --port=6379 --num-cpus=0 --dashboard-host=0.0.0.0 --autoscaling-config=~/ray_bootstrap_config.yaml

worker_start_ray_commands:
  - ray stop
  - ray start --address=$RAY_HEAD_IP:6379
