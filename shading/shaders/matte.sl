/* matte.sl - Lambertian (ambient + diffuse) surface.
 * Written from RISpec 3.2 Appendix A (A.2, "Matte surface").
 */

surface
matte(
    float Ka = 1;
    float Kd = 1)
{
    normal Nf = faceforward(normalize(N), I);

    Oi = Os;
    Ci = Os * Cs * (Ka * ambient() + Kd * diffuse(Nf));
}
