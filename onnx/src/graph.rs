//! A small builder over the ONNX message types: named float tensors,
//! initializers, inputs, outputs and nodes, with a fresh name per
//! intermediate value so the step equations read as arithmetic.

use crate::proto::attribute_proto::AttributeType;
use crate::proto::tensor_proto::DataType;
use crate::proto::tensor_shape_proto::{Dimension, dimension};
use crate::proto::{
    AttributeProto, GraphProto, NodeProto, TensorProto, TensorShapeProto, TypeProto,
    ValueInfoProto, type_proto,
};

/// One dimension of a value: a fixed size, or the batch (`batch`, any size).
#[derive(Debug, Clone, Copy)]
pub enum Dim {
    /// A fixed size.
    Fixed(usize),
    /// The batch: one row per robot or candidate served in one call.
    Batch,
    /// The steps of a whole-sequence model (`steps`, any length).
    Time,
}

/// A graph under construction.
#[derive(Debug, Default)]
pub struct Graph {
    proto: GraphProto,
    next: usize,
}

fn value_info(name: &str, dims: &[Dim], doc: &str) -> ValueInfoProto {
    let dim = dims
        .iter()
        .map(|d| Dimension {
            value: Some(match d {
                Dim::Fixed(n) => dimension::Value::DimValue(*n as i64),
                Dim::Batch => dimension::Value::DimParam("batch".to_owned()),
                Dim::Time => dimension::Value::DimParam("steps".to_owned()),
            }),
            ..Default::default()
        })
        .collect();
    ValueInfoProto {
        name: name.to_owned(),
        r#type: Some(TypeProto {
            value: Some(type_proto::Value::TensorType(type_proto::Tensor {
                elem_type: DataType::Float as i32,
                shape: Some(TensorShapeProto { dim }),
            })),
            ..Default::default()
        }),
        doc_string: doc.to_owned(),
        ..Default::default()
    }
}

impl Graph {
    /// An empty graph called `name`.
    pub fn new(name: &str, doc: &str) -> Graph {
        Graph {
            proto: GraphProto {
                name: name.to_owned(),
                doc_string: doc.to_owned(),
                ..Default::default()
            },
            next: 0,
        }
    }

    /// A float constant of shape `dims` (row-major `values`); returns its name.
    pub fn constant(&mut self, name: &str, dims: &[usize], values: Vec<f32>) -> String {
        self.proto.initializer.push(TensorProto {
            name: name.to_owned(),
            dims: dims.iter().map(|&d| d as i64).collect(),
            data_type: DataType::Float as i32,
            float_data: values,
            ..Default::default()
        });
        name.to_owned()
    }

    /// An int64 constant (an index); returns its name.
    pub fn index_constant(&mut self, name: &str, value: i64) -> String {
        self.proto.initializer.push(TensorProto {
            name: name.to_owned(),
            dims: Vec::new(),
            data_type: DataType::Int64 as i32,
            int64_data: vec![value],
            ..Default::default()
        });
        name.to_owned()
    }

    /// A graph input.
    pub fn input(&mut self, name: &str, dims: &[Dim], doc: &str) -> String {
        self.proto.input.push(value_info(name, dims, doc));
        name.to_owned()
    }

    /// A graph input with a default: an initializer of the same name, which
    /// a runtime uses when the caller leaves the input out (IR >= 4).
    pub fn input_with_default(&mut self, name: &str, value: f32, doc: &str) -> String {
        self.proto.input.push(value_info(name, &[], doc));
        self.constant(name, &[], vec![value])
    }

    /// Names the value `from` as graph output `name`.
    pub fn output(&mut self, from: &str, name: &str, dims: &[Dim], doc: &str) {
        self.node("Identity", &[from], Some(name));
        self.proto.output.push(value_info(name, dims, doc));
    }

    /// A node of operator `op` on `inputs`; returns its output's name
    /// (`out`, or a fresh `t<k>`).
    pub fn node(&mut self, op: &str, inputs: &[&str], out: Option<&str>) -> String {
        let name = match out {
            Some(n) => n.to_owned(),
            None => {
                self.next += 1;
                format!("t{}", self.next)
            }
        };
        self.proto.node.push(NodeProto {
            op_type: op.to_owned(),
            name: format!("{op}_{name}"),
            input: inputs.iter().map(|s| (*s).to_owned()).collect(),
            output: vec![name.clone()],
            ..Default::default()
        });
        name
    }

    /// A `Scan` over `scan_inputs` along axis 1 (batch x time x ...), with
    /// `body` taking the `states` then one step of each scan input, and
    /// giving the new states then one step of each scan output. Returns the
    /// names of the final states and of the scan outputs, `outs` in order.
    pub fn scan(&mut self, body: GraphProto, inputs: &[&str], scanned: usize, outs: &[&str]) {
        let ints = |name: &str, n: usize| AttributeProto {
            name: name.to_owned(),
            r#type: AttributeType::Ints as i32,
            ints: vec![1; n],
            ..Default::default()
        };
        self.proto.node.push(NodeProto {
            op_type: "Scan".to_owned(),
            name: "Scan_steps".to_owned(),
            input: inputs.iter().map(|s| (*s).to_owned()).collect(),
            output: outs.iter().map(|s| (*s).to_owned()).collect(),
            attribute: vec![
                AttributeProto {
                    name: "body".to_owned(),
                    r#type: AttributeType::Graph as i32,
                    g: Some(body),
                    ..Default::default()
                },
                AttributeProto {
                    name: "num_scan_inputs".to_owned(),
                    r#type: AttributeType::Int as i32,
                    i: scanned as i64,
                    ..Default::default()
                },
                ints("scan_input_axes", scanned),
                ints("scan_output_axes", outs.len() - (inputs.len() - scanned)),
            ],
            ..Default::default()
        });
    }

    /// A node of operator `op` with the int attribute `axis = 1` (Gather
    /// along the steps); its output is `out`.
    pub fn node_with_attr_axis1(&mut self, op: &str, inputs: &[&str], out: &str) -> String {
        self.proto.node.push(NodeProto {
            op_type: op.to_owned(),
            name: format!("{op}_{out}"),
            input: inputs.iter().map(|s| (*s).to_owned()).collect(),
            output: vec![out.to_owned()],
            attribute: vec![AttributeProto {
                name: "axis".to_owned(),
                r#type: AttributeType::Int as i32,
                i: 1,
                ..Default::default()
            }],
            ..Default::default()
        });
        out.to_owned()
    }

    /// Declares `name` (made by a node) as a graph output, without a copy.
    pub fn output_as_is(&mut self, name: &str, dims: &[Dim], doc: &str) {
        self.proto.output.push(value_info(name, dims, doc));
    }

    /// `a + b`.
    pub fn add(&mut self, a: &str, b: &str) -> String {
        self.node("Add", &[a, b], None)
    }

    /// `a - b`.
    pub fn sub(&mut self, a: &str, b: &str) -> String {
        self.node("Sub", &[a, b], None)
    }

    /// `a * b`, elementwise.
    pub fn mul(&mut self, a: &str, b: &str) -> String {
        self.node("Mul", &[a, b], None)
    }

    /// `a / b`, elementwise.
    pub fn div(&mut self, a: &str, b: &str) -> String {
        self.node("Div", &[a, b], None)
    }

    /// `a @ b`.
    pub fn matmul(&mut self, a: &str, b: &str) -> String {
        self.node("MatMul", &[a, b], None)
    }

    /// `tanh(a)`.
    pub fn tanh(&mut self, a: &str) -> String {
        self.node("Tanh", &[a], None)
    }

    /// `sigmoid(a)`.
    pub fn sigmoid(&mut self, a: &str) -> String {
        self.node("Sigmoid", &[a], None)
    }

    /// The finished graph.
    pub fn finish(self) -> GraphProto {
        self.proto
    }
}
