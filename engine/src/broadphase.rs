//! The broad phase: a dynamic AABB tree of fat proxies, built and queried as
//! the game's engine does (sibling chosen by the Manhattan distance of
//! centres, no rotations). Its query order decides which of two contacts
//! created in the same step is older, and so the order in which the solver
//! visits a body's contacts.

use serde::{Deserialize, Serialize};

use crate::math::{Aabb, Vec2};

const NULL: usize = usize::MAX;

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Node {
    aabb: Aabb,
    parent: usize,
    child1: usize,
    child2: usize,
    /// The body of a leaf; `NULL` for an internal node.
    body: usize,
    /// The union of the collision categories of the leaves below (a leaf's
    /// own category). A query skips a subtree none of whose leaves its mask
    /// accepts: every pair there would be rejected by the filter anyway, so
    /// the pairs found, and their order, are unchanged.
    categories: u16,
}

impl Node {
    fn is_leaf(&self) -> bool {
        self.child1 == NULL
    }
}

/// Whether every coordinate of `a` is finite.
pub(crate) fn aabb_is_finite(a: &Aabb) -> bool {
    [a.lo.x, a.lo.y, a.hi.x, a.hi.y]
        .iter()
        .all(|v| v.is_finite())
}

fn center(a: &Aabb) -> Vec2 {
    Vec2::new((a.lo.x + a.hi.x) / 2.0, (a.lo.y + a.hi.y) / 2.0)
}

/// A dynamic tree of fat AABBs, one leaf per body.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct DynamicTree {
    nodes: Vec<Node>,
    free: Vec<usize>,
    root: usize,
    #[serde(skip)]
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
            categories: 0,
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

    /// Adds a leaf for `body` (collision category `category`) with fat bounds
    /// `fat`; returns its proxy id.
    pub fn create_proxy(&mut self, fat: Aabb, body: usize, category: u16) -> usize {
        let id = self.allocate();
        self.nodes[id].aabb = fat;
        self.nodes[id].body = body;
        self.nodes[id].categories = category;
        self.insert_leaf(id);
        id
    }

    /// Whether this is a well-formed tree whose leaves are exactly the bodies'
    /// proxies (used to vet a decoded snapshot, so that every later walk up
    /// or down the tree ends): every link in range and mirrored by the
    /// child's parent link, no node reached twice, every node either in the
    /// tree or on the free list (once), leaf `proxies[b]` holding body `b`
    /// with its collision category `categories[b]`, every internal node
    /// holding the union of its children's categories, every bound finite.
    pub fn check_consistent(
        &self,
        proxies: &[usize],
        categories: &[u16],
    ) -> Result<(), &'static str> {
        let n = self.nodes.len();
        let n_bodies = proxies.len();
        // A tree of n leaves has 2n - 1 nodes; moving a proxy frees one node
        // and takes one, so no game holds more.
        if n_bodies == 0 || n > 2 * n_bodies || self.root >= n {
            return Err("broad-phase tree size or root out of range");
        }
        if self.nodes[self.root].parent != NULL {
            return Err("broad-phase root has a parent");
        }
        let mut seen = vec![false; n];
        for &i in &self.free {
            if i >= n || seen[i] {
                return Err("broad-phase free list out of range or repeated");
            }
            seen[i] = true;
        }
        let mut leaves = 0;
        let mut stack = vec![self.root];
        while let Some(i) = stack.pop() {
            if seen[i] {
                return Err("broad-phase node reached twice or also free");
            }
            seen[i] = true;
            let node = &self.nodes[i];
            if !aabb_is_finite(&node.aabb) {
                return Err("broad-phase bounds not finite");
            }
            if node.is_leaf() {
                if node.child2 != NULL || node.body >= n_bodies || proxies[node.body] != i {
                    return Err("broad-phase leaf is not its body's proxy");
                }
                if node.categories != categories[node.body] {
                    return Err("broad-phase leaf category is not its body's");
                }
                leaves += 1;
                continue;
            }
            let (a, b) = (node.child1, node.child2);
            if a >= n || b >= n || a == b || node.body != NULL {
                return Err("broad-phase node link out of range");
            }
            if self.nodes[a].parent != i || self.nodes[b].parent != i {
                return Err("broad-phase child and parent links disagree");
            }
            if node.categories != self.nodes[a].categories | self.nodes[b].categories {
                return Err("broad-phase node category is not its children's union");
            }
            stack.push(a);
            stack.push(b);
        }
        if leaves != n_bodies || seen.iter().any(|&s| !s) {
            return Err("broad-phase tree does not hold every proxy and node once");
        }
        Ok(())
    }

    pub fn fat_aabb(&self, proxy: usize) -> &Aabb {
        &self.nodes[proxy].aabb
    }

    /// Whether node `id` passes [`DynamicTree::query`]'s test for `aabb` and
    /// `mask` (the query returns a leaf when it and its ancestors pass).
    pub fn passes(&self, id: usize, aabb: &Aabb, mask: u16) -> bool {
        let node = &self.nodes[id];
        node.categories & mask != 0 && node.aabb.overlaps(aabb)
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
            // An index rather than a branch: the nearer child is a coin toss
            // to the branch predictor, and a conditional move costs nothing.
            sibling = [c2, c1][usize::from(norm1 < norm2)];
        }
        let node1 = self.nodes[sibling].parent;
        let node2 = self.allocate();
        self.nodes[node2].parent = node1;
        self.nodes[node2].aabb = self.nodes[leaf].aabb.union(&self.nodes[sibling].aabb);
        self.nodes[node2].categories = self.nodes[leaf].categories | self.nodes[sibling].categories;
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
        // The bounds refit above stops early, as the game's does; the category
        // unions are brought up to date separately.
        self.refresh_categories(node1);
    }

    /// Recomputes the category unions from `node` up to the root, stopping
    /// where nothing changes (the ancestors above are then unchanged too).
    fn refresh_categories(&mut self, mut node: usize) {
        while node != NULL {
            let (a, b) = (self.nodes[node].child1, self.nodes[node].child2);
            let union = self.nodes[a].categories | self.nodes[b].categories;
            if union == self.nodes[node].categories {
                break;
            }
            self.nodes[node].categories = union;
            node = self.nodes[node].parent;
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
        self.refresh_categories(node1);
    }

    /// Bodies whose fat bounds overlap `aabb` and whose category `mask`
    /// accepts, in the tree's traversal order (a stack: the second child is
    /// visited first). Skipping the subtrees the mask rejects leaves the
    /// order of the other leaves as a full traversal would give it.
    pub fn query(&mut self, aabb: &Aabb, mask: u16, out: &mut Vec<usize>) {
        out.clear();
        if self.root == NULL {
            return;
        }
        self.stack.clear();
        self.stack.push(self.root);
        while let Some(id) = self.stack.pop() {
            if self.passes(id, aabb, mask) {
                let node = &self.nodes[id];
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

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(x: f64, y: f64, h: f64) -> Aabb {
        Aabb {
            lo: Vec2::new(x - h, y - h),
            hi: Vec2::new(x + h, y + h),
        }
    }

    /// A tiny deterministic generator (tests must not depend on a crate).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn masked_query_keeps_the_order_of_a_full_traversal() {
        let mut state = 7u64;
        let mut tree = DynamicTree::new();
        let categories = [0x0001u16, 0x0002, 0x0004];
        let mut proxies = Vec::new();
        for body in 0..24 {
            let fat = boxed(
                lcg(&mut state) * 20.0,
                lcg(&mut state) * 5.0,
                0.5 + lcg(&mut state),
            );
            let category = categories[body % 3];
            proxies.push((tree.create_proxy(fat, body, category), category));
        }
        let mut checked = 0;
        for round in 0..400 {
            let (proxy, _) = proxies[round % proxies.len()];
            let fat = boxed(
                lcg(&mut state) * 20.0,
                lcg(&mut state) * 5.0,
                0.5 + lcg(&mut state),
            );
            tree.move_proxy(proxy, fat);
            let probe = boxed(lcg(&mut state) * 20.0, lcg(&mut state) * 5.0, 2.0);
            let mut all = Vec::new();
            tree.query(&probe, 0xFFFF, &mut all);
            for mask in [0xFFFDu16, 0x0001, 0x0006, 0x0000] {
                let expected: Vec<usize> = all
                    .iter()
                    .copied()
                    .filter(|&b| categories[b % 3] & mask != 0)
                    .collect();
                let mut got = Vec::new();
                tree.query(&probe, mask, &mut got);
                assert_eq!(got, expected, "round {round}, mask {mask:#06x}");
                checked += expected.len();
            }
        }
        // The probes must actually find something, or the test proves nothing.
        assert!(checked > 1000, "only {checked} hits");
    }

    /// A tree of `n` unit boxes in a row, with its proxies and categories.
    fn row(n: usize) -> (DynamicTree, Vec<usize>, Vec<u16>) {
        let mut tree = DynamicTree::new();
        let proxies = (0..n)
            .map(|b| tree.create_proxy(boxed(b as f64, 0.0, 0.5), b, 1))
            .collect();
        (tree, proxies, vec![1; n])
    }

    #[test]
    fn crafted_trees_are_refused() {
        let (tree, proxies, categories) = row(6);
        assert_eq!(tree.check_consistent(&proxies, &categories), Ok(()));
        let refused = |change: &dyn Fn(&mut DynamicTree, &mut Vec<usize>)| {
            let (mut t, mut p) = (tree.clone(), proxies.clone());
            change(&mut t, &mut p);
            t.check_consistent(&p, &categories).is_err()
        };
        let leaf = proxies[3];
        let parent = tree.nodes[leaf].parent;
        // A parent link that loops, a node both in the tree and free, a
        // proxy naming an internal node, a leaf without a parent, a bound
        // that is not finite, a stale category union, a second root.
        assert!(refused(&|t, _| t.nodes[parent].parent = parent));
        assert!(refused(&|t, _| t.free.push(leaf)));
        assert!(refused(&|_, p| p[3] = parent));
        assert!(refused(&|t, _| t.nodes[leaf].parent = NULL));
        assert!(refused(&|t, _| t.nodes[leaf].aabb.hi.x = f64::NAN));
        assert!(refused(&|t, _| t.nodes[parent].categories = 7));
        assert!(refused(&|t, _| t.nodes[t.root].parent = leaf));
        assert!(refused(&|t, _| t.nodes.push(t.nodes[leaf].clone())));
        assert!(refused(&|t, _| t.root = NULL));
    }
}
