# TorchRL loggers: CSV always; TensorBoard as well when the package is installed.
tensorboard: auto             # auto | true | false
progress_bar: true
