# Ray cluster launcher config for physlearn (https://docs.ray.io/en/latest/cluster/vms/references/ray-cluster-configuration.html).
#   ray up cluster/ray-cluster.yaml          # start head + workers
#   ray dashboard cluster/ray-cluster.yaml   # forward the dashboard (port 8265) to localhost
#   ray job submit --address http://127.0.0.1:8265 --working-dir . \
#       --runtime-env-json '{"excludes": [".venv", "runs", ".git"], "pip": ["-e ."]}' \
#       -- physlearn agent pretrain-catch --config configs/catch.yaml --set rollout.workers=15
#   ray down cluster/ray-cluster.yaml
# CPU only: rollout workers take 1 CPU each, the driver (learner) runs on the head.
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
    resources: {"CPU": 4}
    node_config:
      InstanceType: c6i.xlarge
      ImageId: ami-0905a3c97561e0b69   # Ubuntu 22.04 LTS, eu-west-1; replace for your region
  cpu_worker:
    min_workers: 0
    max_workers: 4
    resources: {"CPU": 16}
    node_config:
      InstanceType: c6i.4xlarge
      ImageId: ami-0905a3c97561e0b69

head_node_type: head

file_mounts: {}

setup_commands:
  - sudo apt-get update -y && sudo apt-get install -y python3-pip python3-venv
  - python3 -m pip install --upgrade pip
  - python3 -m pip install "ray[default]==2.60.*" "torch" numpy pymunk pyyaml tqdm tensorboard gymnasium

head_start_ray_commands:
  - ray stop
  - ray start --head --port=6379 --dashboard-host=0.0.0.0 --autoscaling-config=~/ray_bootstrap_config.yaml

worker_start_ray_commands:
  - ray stop
  - ray start --address=$RAY_HEAD_IP:6379
