//! The broad phase: a dynamic AABB tree of fat proxies, built and queried as
//! the game's engine does (sibling chosen by the Manhattan distance of
//! centres, no rotations). Its query order decides which of two contacts
//! created in the same step is older, and so the order in which the solver
//! visits a body's contacts.

use crate::math::{Aabb, Vec2};

const NULL: usize = usize::MAX;

#[derive(Clone, Debug)]
struct Node {
    aabb: Aabb,
    parent: usize,
    child1: usize,
    child2: usize,
    /// The body of a leaf; `NULL` for an internal node.
    body: usize,
}

impl Node {
    fn is_leaf(&self) -> bool {
        self.child1 == NULL
    }
}

fn center(a: &Aabb) -> Vec2 {
    Vec2::new((a.lo.x + a.hi.x) / 2.0, (a.lo.y + a.hi.y) / 2.0)
}

/// A dynamic tree of fat AABBs, one leaf per body.
#[derive(Clone, Debug, Default)]
pub struct DynamicTree {
    nodes: Vec<Node>,
    free: Vec<usize>,
    root: usize,
    stack: Vec<usize>,
}

impl DynamicTree {
    pub fn new() -> DynamicTree {
        DynamicTree {
            nodes: Vec::new(),
            free: Vec::new(),
            root: NULL,
            stack: Vec::new(),
        }
    }

    fn allocate(&mut self) -> usize {
        let node = Node {
            aabb: Aabb {
                lo: Vec2::ZERO,
                hi: Vec2::ZERO,
            },
            parent: NULL,
            child1: NULL,
            child2: NULL,
            body: NULL,
        };
        // Freed nodes are reused last-in, first-out.
        if let Some(id) = self.free.pop() {
            self.nodes[id] = node;
            id
        } else {
            self.nodes.push(node);
            self.nodes.len() - 1
        }
    }

    /// Adds a leaf for `body` with fat bounds `fat`; returns its proxy id.
    pub fn create_proxy(&mut self, fat: Aabb, body: usize) -> usize {
        let id = self.allocate();
        self.nodes[id].aabb = fat;
        self.nodes[id].body = body;
        self.insert_leaf(id);
        id
    }

    pub fn fat_aabb(&self, proxy: usize) -> &Aabb {
        &self.nodes[proxy].aabb
    }

    /// Re-inserts a proxy with new fat bounds.
    pub fn move_proxy(&mut self, proxy: usize, fat: Aabb) {
        self.remove_leaf(proxy);
        self.nodes[proxy].aabb = fat;
        self.insert_leaf(proxy);
    }

    fn insert_leaf(&mut self, leaf: usize) {
        if self.root == NULL {
            self.root = leaf;
            self.nodes[leaf].parent = NULL;
            return;
        }
        let c = center(&self.nodes[leaf].aabb);
        let mut sibling = self.root;
        while !self.nodes[sibling].is_leaf() {
            let (c1, c2) = (self.nodes[sibling].child1, self.nodes[sibling].child2);
            let d1 = center(&self.nodes[c1].aabb);
            let d2 = center(&self.nodes[c2].aabb);
            let norm1 = (d1.x - c.x).abs() + (d1.y - c.y).abs();
            let norm2 = (d2.x - c.x).abs() + (d2.y - c.y).abs();
            sibling = if norm1 < norm2 { c1 } else { c2 };
        }
        let node1 = self.nodes[sibling].parent;
        let node2 = self.allocate();
        self.nodes[node2].parent = node1;
        self.nodes[node2].aabb = self.nodes[leaf].aabb.union(&self.nodes[sibling].aabb);
        self.nodes[node2].child1 = sibling;
        self.nodes[node2].child2 = leaf;
        self.nodes[sibling].parent = node2;
        self.nodes[leaf].parent = node2;
        if node1 == NULL {
            self.root = node2;
            return;
        }
        if self.nodes[node1].child1 == sibling {
            self.nodes[node1].child1 = node2;
        } else {
            self.nodes[node1].child2 = node2;
        }
        let (mut n1, mut n2) = (node1, node2);
        while n1 != NULL {
            if self.nodes[n1].aabb.contains(&self.nodes[n2].aabb) {
                break;
            }
            let (a, b) = (self.nodes[n1].child1, self.nodes[n1].child2);
            self.nodes[n1].aabb = self.nodes[a].aabb.union(&self.nodes[b].aabb);
            n2 = n1;
            n1 = self.nodes[n1].parent;
        }
    }

    fn remove_leaf(&mut self, leaf: usize) {
        if leaf == self.root {
            self.root = NULL;
            return;
        }
        let node2 = self.nodes[leaf].parent;
        let node1 = self.nodes[node2].parent;
        let sibling = if self.nodes[node2].child1 == leaf {
            self.nodes[node2].child2
        } else {
            self.nodes[node2].child1
        };
        self.free.push(node2);
        if node1 == NULL {
            self.root = sibling;
            self.nodes[sibling].parent = NULL;
            return;
        }
        if self.nodes[node1].child1 == node2 {
            self.nodes[node1].child1 = sibling;
        } else {
            self.nodes[node1].child2 = sibling;
        }
        self.nodes[sibling].parent = node1;
        let mut n = node1;
        while n != NULL {
            let old = self.nodes[n].aabb;
            let (a, b) = (self.nodes[n].child1, self.nodes[n].child2);
            self.nodes[n].aabb = self.nodes[a].aabb.union(&self.nodes[b].aabb);
            if old.contains(&self.nodes[n].aabb) {
                break;
            }
            n = self.nodes[n].parent;
        }
    }

    /// Bodies whose fat bounds overlap `aabb`, in the tree's traversal order
    /// (a stack: the second child is visited first).
    pub fn query(&mut self, aabb: &Aabb, out: &mut Vec<usize>) {
        out.clear();
        if self.root == NULL {
            return;
        }
        self.stack.clear();
        self.stack.push(self.root);
        while let Some(id) = self.stack.pop() {
            let node = &self.nodes[id];
            if node.aabb.overlaps(aabb) {
                if node.is_leaf() {
                    out.push(node.body);
                } else {
                    self.stack.push(node.child1);
                    self.stack.push(node.child2);
                }
            }
        }
    }
}
