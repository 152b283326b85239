"""Converts MediaPipe Pose's two models, as the mediapipe wheel ships them, to ONNX (tf2onnx).

    python convert.py MODEL.tflite MODEL.onnx

Run once, by hand, in a virtual environment with tensorflow-cpu==2.15.1, tf2onnx==1.17.0,
onnx==1.15.0 (README.md beside the models gives the versions and checksums). Two things tf2onnx
cannot do alone, both for pose_detection.tflite:
- its weights are stored sparse (DENSIFY ops, which tf2onnx has no handler for): the dense values
  are read from TensorFlow Lite's own interpreter after one run, put in place of the sparse
  buffers, and DENSIFY becomes an identity;
- the interpreter's get_tensor_details() segfaults on that graph, so tf2onnx takes the tensor
  shapes written in the file.
"""
import sys

import numpy as np
import tensorflow as tf
from tensorflow.python.framework import tensor_util
from tf2onnx import convert, tflite_utils
from tf2onnx.handler import tfl_op
from tf2onnx.tflite.Model import Model
from tf2onnx.tflite_utils import lookup_enum


def dense_values(path):
    """The sparse buffers' bytes -> the dense values TensorFlow Lite makes of them."""
    buf = bytearray(open(path, "rb").read())
    model = Model.GetRootAsModel(buf, 0)
    graph = model.Subgraphs(0)
    codes = {}
    for i in range(model.OperatorCodesLength()):
        oc = model.OperatorCodes(i)
        codes[i] = lookup_enum(max(oc.DeprecatedBuiltinCode(), oc.BuiltinCode()), "BuiltinOperator")
    interp = tf.lite.Interpreter(
        path,
        experimental_op_resolver_type=tf.lite.experimental.OpResolverType.BUILTIN_WITHOUT_DEFAULT_DELEGATES,
        experimental_preserve_all_tensors=True,
    )
    interp.allocate_tensors()
    interp.invoke()
    out = {}
    for i in range(graph.OperatorsLength()):
        op = graph.Operators(i)
        if codes[op.OpcodeIndex()] != "DENSIFY":
            continue
        sparse = graph.Tensors(op.Inputs(0))
        data = model.Buffers(sparse.Buffer()).DataAsNumpy().tobytes()
        out[data] = np.array(interp.get_tensor(op.Outputs(0)))
    return out


@tfl_op(["TFL_DENSIFY"], tf_op="Identity")
class Densify:
    """The sparse constant was densified in place (`dense_values`): pass it through."""

    @classmethod
    def to_tf(cls, ctx, node, **kwargs):
        pass


def main(src, dst):
    dense = dense_values(src)
    if dense:
        make = tensor_util.MakeNdarray

        def make_dense(t):
            return dense.get(t.tensor_content, None) if t.tensor_content in dense else make(t)

        tflite_utils.tensor_util.MakeNdarray = make_dense

        def refuse(self):
            raise RuntimeError("shapes from the model file")

        tf.lite.Interpreter.get_tensor_details = refuse
    sys.argv = ["tf2onnx", "--tflite", src, "--output", dst, "--opset", "13"]
    convert.main()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
