// sin and cos to about one ulp on every device. GLSL's built-ins only promise 2^-11 absolute
// error in [-pi, pi] and nothing outside, and the trunk's turn angle reaches four turns. The
// argument is reduced by pi/2 in double (exact enough for any angle of the pose), then Cephes'
// minimax polynomials on [-pi/4, pi/4].
void sin_cos(float x, out float s, out float c) {
    double xd = double(x);
    double q = floor(xd * 0.63661977236758134LF + 0.5LF);
    precise float r = float(xd - q * 1.5707963267948966LF);
    precise float z = r * r;
    precise float sp = ((-1.9515295891e-4 * z + 8.3321608736e-3) * z - 1.6666654611e-1) * z * r + r;
    precise float cp = ((2.443315711809948e-5 * z - 1.388731625493765e-3) * z + 4.166664568298827e-2) * z * z - 0.5 * z + 1.0;
    int n = int(q) & 3;
    if (n == 0) { s = sp; c = cp; }
    else if (n == 1) { s = cp; c = -sp; }
    else if (n == 2) { s = -sp; c = -cp; }
    else { s = -cp; c = sp; }
}
