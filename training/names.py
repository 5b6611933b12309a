"""The names and limits of a training run (standard library only: the CLI lists them on a plain install)."""

ENV_ID = "BUVDepth-v0"
# the algorithms with a shipped hyperparameter file; A2C and DDPG are not offered (no tuned file).
# ppo_lstm is sb3-contrib's RecurrentPPO: PPO with an LSTM in the policy (a memory of the episode)
ALGOS = ("ppo", "sac", "td3", "ppo_lstm")
POLICIES = {"ppo": "MlpPolicy", "sac": "MlpPolicy", "td3": "MlpPolicy", "ppo_lstm": "MlpLstmPolicy"}
VEC_KINDS = ("native", "dummy", "subproc")
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")
MAX_TIMESTEPS = 10**10  # 10 billion env steps: days of training on this project's machines
MAX_N_ENVS = 65_536
MAX_SEED = 2**32 - 1 - MAX_N_ENVS  # NumPy's legacy seeding takes < 2**32; sub-env i gets seed + i
MAX_TORCH_THREADS = 256
MAX_FRAME_STACK = 16  # observations a policy sees at once (frame_stack): 16 x 10 values
MAX_VELOCITY_LOWPASS = 5.0  # s: the velocity inputs' low-pass time constant (velocity_lowpass; 0 is none)
