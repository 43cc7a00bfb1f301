"""Text to goal coordinates for K robots: prompt template, LLM client, reply parser, resampling,
built-in offline shapes, and the synth node. Importing this package loads no ROS and no torch."""
from .config import SynthConfig
from .errors import (LLMConnectionError, LLMReplyError, ShapeDoesNotFit, SynthesisError,
                     UnknownShape)
from .synthesis import (SynthResult, split_chain, synthesize, synthesize_chain,
                        synthesize_chain_detailed, synthesize_detailed)

__all__ = ["SynthConfig", "SynthesisError", "ShapeDoesNotFit", "UnknownShape", "LLMReplyError",
           "LLMConnectionError", "SynthResult", "split_chain", "synthesize", "synthesize_chain",
           "synthesize_detailed", "synthesize_chain_detailed"]
