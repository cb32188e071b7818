"""Run-time files: landmark models and the default avatar, fetched and checked by set-up."""

from .paths import SETUP_COMMAND, data_dir, model_path, require_file

__all__ = ["SETUP_COMMAND", "data_dir", "model_path", "require_file"]
